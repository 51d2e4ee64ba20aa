"""The new parts switched off give the original loop bit for bit.

Reference values recorded with the loop before the stepper refactor (the single
``track()`` function): a few log samples, sums of columns and the RMSEs, as exact
float hex strings. Defaults: estimator "none", plant vehicle = nominal, no delays, a
pose fix every plant step.
"""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_paths import parking_path

from reachpark.simulation import DisturbanceConfig, track
from reachpark.vehicle import VehicleParams

REFERENCE = {
    "7m-bottom/paper": {
        "n": 3518,
        "idx": [0, 502, 1172, 1759, 2345, 3517],
        "x": [
            "0x1.04f5c28f5c28fp+3",
            "0x1.f7c79b109b3cfp+2",
            "0x1.1450efd9aef1cp+3",
            "0x1.fc52c9e7e0ca6p+2",
            "0x1.e1595c8faf770p+2",
            "0x1.75cdda701d3a2p-7",
        ],
        "y": [
            "-0x1.2000000000000p+2",
            "-0x1.1a16fb81734a5p+1",
            "0x1.dc4927bc21b39p+0",
            "0x1.2e9618c823f38p+0",
            "0x1.9d5866db1430ap-1",
            "0x1.21b66cc419ed4p-10",
        ],
        "psi": [
            "0x1.921fb54442d18p+0",
            "0x1.c905ccaf44972p+0",
            "0x1.c6d41ca3f2bdep-1",
            "0x1.51ee1ea418d67p-1",
            "0x1.92b29cfcbc87bp-1",
            "-0x1.83aa8a3decc52p-8",
        ],
        "steer": [
            "0x0.0p+0",
            "-0x1.113adc40b46b2p-6",
            "-0x1.614e59da94c8cp-2",
            "0x1.4a435bcdef858p-4",
            "0x1.097e594d48554p-1",
            "-0x1.6640c94676992p-2",
        ],
        "steer_cmd": [
            "0x1.999999999999ap-5",
            "-0x1.4d7718ce7977cp-5",
            "-0x1.2e1b26a761959p-2",
            "0x1.f5da3c048ae2cp-6",
            "0x1.18d35471a66cdp-1",
            "-0x1.66ea44320a4afp-2",
        ],
        "rmse_lat": "0x1.c591e1c3e4a7dp-8",
        "rmse_psi": "0x1.66a44f8f6f52dp-9",
        "sum_x": "0x1.6a06ad9446961p+14",
        "sum_steer": "0x1.ea88937f95266p+5",
    },
    "7m-bottom/noisy": {
        "n": 3464,
        "idx": [0, 494, 1154, 1732, 2309, 3463],
        "x": [
            "0x1.04f5c28f5c28fp+3",
            "0x1.f855e8b54b4fdp+2",
            "0x1.144182248fe95p+3",
            "0x1.fcab6bc05e181p+2",
            "0x1.e14ce9047a052p+2",
            "0x1.c7820fde6bbb8p-7",
        ],
        "y": [
            "-0x1.2000000000000p+2",
            "-0x1.1f921762cee57p+1",
            "0x1.db8aeadf9611bp+0",
            "0x1.2ff6560fecf4ep+0",
            "0x1.9dc3124cdf0ebp-1",
            "-0x1.0ece425a56f36p-11",
        ],
        "psi": [
            "0x1.921fb54442d18p+0",
            "0x1.c9a68ec5eef7cp+0",
            "0x1.c7ffe30562335p-1",
            "0x1.53ff6b8fe94acp-1",
            "0x1.91f24df8a1c44p-1",
            "-0x1.49cac2eb22f77p-8",
        ],
        "steer": [
            "0x0.0p+0",
            "0x1.4bef879c2e8cdp-6",
            "-0x1.885203a198a08p-2",
            "0x1.b7323c1457868p-4",
            "0x1.d5a1327b80d4dp-2",
            "-0x1.52884eda2f5d0p-2",
        ],
        "steer_cmd": [
            "0x1.999999999999ap-5",
            "-0x1.9b1539da3b6f8p-7",
            "-0x1.551ed06e656d5p-2",
            "0x1.d4cade8f15736p-5",
            "0x1.046a32d75a040p-1",
            "-0x1.55f19ec83b434p-2",
        ],
        "rmse_lat": "0x1.f38858bcc02f8p-8",
        "rmse_psi": "0x1.c81dfe026d062p-9",
        "sum_x": "0x1.670f697906f1bp+14",
        "sum_steer": "0x1.442ed496c4e45p+6",
    },
    "7m-bottom/none": {
        "n": 3510,
        "idx": [0, 501, 1170, 1755, 2340, 3509],
        "x": [
            "0x1.04f5c28f5c28fp+3",
            "0x1.f7a1e777e0650p+2",
            "0x1.148bcdd0ae613p+3",
            "0x1.fc90d11b309f9p+2",
            "0x1.e16aaeba42a72p+2",
            "0x1.64685e8c5d0ddp-7",
        ],
        "y": [
            "-0x1.2000000000000p+2",
            "-0x1.173c82e2ed4e4p+1",
            "0x1.dab2b639c8c6bp+0",
            "0x1.2cfc84254c85dp+0",
            "0x1.9bffaff10fd93p-1",
            "-0x1.62c4850de24dap-11",
        ],
        "psi": [
            "0x1.921fb54442d18p+0",
            "0x1.c949d6cd8a8b5p+0",
            "0x1.c79bc2c6a0007p-1",
            "0x1.5109c1f25a464p-1",
            "0x1.914d7091a7398p-1",
            "-0x1.4c2f3d9b8b5dep-8",
        ],
        "steer": [
            "0x0.0p+0",
            "-0x1.8c69ffaf77034p-5",
            "-0x1.3888b9c81d2e2p-2",
            "0x1.7fa16766eb449p-8",
            "0x1.10b2dcec4d621p-1",
            "-0x1.595e0c5a1971ap-2",
        ],
        "steer_cmd": [
            "0x1.999999999999ap-5",
            "-0x1.4cbe2cba72a67p-4",
            "-0x1.05558694e9fafp-2",
            "-0x1.69a56cacbc311p-5",
            "0x1.197b30ba77e6bp-1",
            "-0x1.595847dbba040p-2",
        ],
        "rmse_lat": "0x1.0bda6c89266adp-10",
        "rmse_psi": "0x1.226c31bf800afp-10",
        "sum_x": "0x1.681b86d86abfap+14",
        "sum_steer": "0x1.55f7347950fb2p+5",
    },
    "synthetic-1/paper": {
        "n": 3884,
        "idx": [0, 971, 1942, 2913, 3883],
        "x": [
            "0x1.f5abaf814e000p+1",
            "0x1.04b0c7d902fccp+3",
            "0x1.23954632f3165p+3",
            "0x1.c0b1d7c5afdd5p+2",
            "0x1.0a225914976c9p-7",
        ],
        "y": [
            "0x1.0cb2e446f6683p+1",
            "0x1.7141afedc99b1p+1",
            "0x1.c214992dd7e1fp+1",
            "0x1.8fb1acc628cafp+0",
            "-0x1.4fdd40f42ecaep-11",
        ],
        "psi": [
            "0x1.8983bfa016788p-5",
            "0x1.19e19e90e7074p-1",
            "0x1.2a3ec7fbaddc0p-1",
            "0x1.473f08bf48f2bp-1",
            "-0x1.4a5f24f7ddc36p-11",
        ],
        "steer": [
            "0x0.0p+0",
            "0x1.00534b52c050ap-1",
            "-0x1.2496d3968d2d9p-3",
            "0x1.c077488a3bc79p-2",
            "0x1.3af25c324bb5dp-6",
        ],
        "steer_cmd": [
            "0x0.0p+0",
            "0x1.093aca44e8aabp-1",
            "-0x1.8afd39fcf3940p-3",
            "0x1.cca7f2859dbc1p-2",
            "0x1.1df711baf6679p-6",
        ],
        "rmse_lat": "0x1.ebdc7289c796ap-9",
        "rmse_psi": "0x1.aaf9a1a358d9cp-10",
        "sum_x": "0x1.89f9fa75f5ed0p+14",
        "sum_steer": "0x1.925ad84879288p+8",
    },
    "synthetic-1/noisy": {
        "n": 3880,
        "idx": [0, 970, 1940, 2910, 3879],
        "x": [
            "0x1.f5abaf814e000p+1",
            "0x1.04596414be698p+3",
            "0x1.23a45eb5c65b5p+3",
            "0x1.c7075fdf07f09p+2",
            "0x1.fe2fdebb33df4p-7",
        ],
        "y": [
            "0x1.0cb2e446f6683p+1",
            "0x1.7074d2b5897acp+1",
            "0x1.c229cb3e5263ep+1",
            "0x1.a2ddfdfb344e9p+0",
            "0x1.428833ebe6e4ap-11",
        ],
        "psi": [
            "0x1.8983bfa016788p-5",
            "0x1.1974c0425b8d3p-1",
            "0x1.2984bbacd5792p-1",
            "0x1.5382b5c8de46ep-1",
            "-0x1.f4b8d2f6427d8p-11",
        ],
        "steer": [
            "0x0.0p+0",
            "0x1.f970d15957b09p-2",
            "-0x1.1951ec3141034p-5",
            "0x1.b03e3949401e3p-2",
            "0x1.98931434aa6d6p-5",
        ],
        "steer_cmd": [
            "0x0.0p+0",
            "0x1.c63d9e26247d6p-2",
            "-0x1.5975c2e56d4e7p-4",
            "0x1.e3716c7c73516p-2",
            "0x1.cb0eaffd8d67cp-5",
        ],
        "rmse_lat": "0x1.f0fdef7569e20p-9",
        "rmse_psi": "0x1.315dc6f43d5f6p-9",
        "sum_x": "0x1.8b7a40a336b5ep+14",
        "sum_steer": "0x1.8d2896f3d7d4ep+8",
    },
    "synthetic-3/paper": {
        "n": 5033,
        "idx": [0, 1258, 2516, 3774, 5032],
        "x": [
            "0x1.957cebaba80aep+2",
            "0x1.2353ea44b5f58p+3",
            "0x1.2484b5548514fp+3",
            "0x1.00419a94525cap+3",
            "0x1.2dc525ac3499bp-7",
        ],
        "y": [
            "0x1.d45b8b0980c0cp+1",
            "0x1.9c88b4804e97cp+1",
            "0x1.c4b27bbca7840p+1",
            "0x1.4121864193b3cp+1",
            "-0x1.b7810795b47f6p-11",
        ],
        "psi": [
            "-0x1.51d3a0eac5c7ep-3",
            "0x1.42105cc261213p-3",
            "0x1.28ce62b7fae9ap-1",
            "0x1.cb2a7521a5fa5p-1",
            "-0x1.387fd1f04c2eap-10",
        ],
        "steer": [
            "0x0.0p+0",
            "0x1.44a2df852648cp-5",
            "-0x1.4bb8b7b583b79p-7",
            "0x1.07f3a4ad2b0b4p-1",
            "0x1.50da8351e5603p-6",
        ],
        "steer_cmd": [
            "0x0.0p+0",
            "0x1.8da0f3aa60f8cp-5",
            "-0x1.47984f2bb5795p-7",
            "0x1.09fb0883f81fdp-1",
            "0x1.5ada41413df9dp-6",
        ],
        "rmse_lat": "0x1.09144173cd86bp-8",
        "rmse_psi": "0x1.c664c550d371ap-10",
        "sum_x": "0x1.263b84a8a4c53p+15",
        "sum_steer": "0x1.6ba737020de2ap+8",
    },
    "synthetic-3/noisy": {
        "n": 4991,
        "idx": [0, 1247, 2495, 3743, 4990],
        "x": [
            "0x1.957cebaba80aep+2",
            "0x1.2222dfe5d2623p+3",
            "0x1.26caf2594536ap+3",
            "0x1.0046ddaff6e40p+3",
            "0x1.c1fd909193730p-7",
        ],
        "y": [
            "0x1.d45b8b0980c0cp+1",
            "0x1.9bad8987539fbp+1",
            "0x1.cad6f61f9b010p+1",
            "0x1.40d09fcde5d07p+1",
            "0x1.2d7b4caa5e67fp-11",
        ],
        "psi": [
            "-0x1.51d3a0eac5c7ep-3",
            "0x1.3e3f12f683b41p-3",
            "0x1.29976843ce308p-1",
            "0x1.cc91557bebedfp-1",
            "-0x1.33e4a9c99e2e3p-10",
        ],
        "steer": [
            "0x0.0p+0",
            "-0x1.0d18891b7a3ecp-6",
            "0x1.a49e33ca13fe0p-5",
            "0x1.fd397a95b4dbdp-2",
            "0x1.2ed470cf99156p-5",
        ],
        "steer_cmd": [
            "0x0.0p+0",
            "-0x1.026cd898bb793p-6",
            "0x1.9f1be6b1d6cbdp-4",
            "0x1.0a33ddddd8f49p-1",
            "0x1.7f233a1493878p-5",
        ],
        "rmse_lat": "0x1.bc136f94041c7p-9",
        "rmse_psi": "0x1.3ee54fafb56adp-9",
        "sum_x": "0x1.24d086a0ea802p+15",
        "sum_steer": "0x1.4a1166e8a6ffcp+8",
    },
}


def _check(r, ref):
    log = r.log
    assert r.status == "parked"
    assert len(log["t"]) == ref["n"]
    for col in ("x", "y", "psi", "steer", "steer_cmd"):
        got = [float(log[col][i]).hex() for i in ref["idx"]]
        assert got == ref[col], col
    assert float(np.sum(log["x"])).hex() == ref["sum_x"]
    assert float(np.sum(log["steer"])).hex() == ref["sum_steer"]
    assert r.metrics["rmse_lat_m"].hex() == ref["rmse_lat"]
    assert r.metrics["rmse_psi_rad"].hex() == ref["rmse_psi"]


@pytest.mark.parametrize("n_cusps", [1, 3])
@pytest.mark.parametrize("profile", ["paper", "noisy"])
def test_synthetic_paths_bit_for_bit(n_cusps, profile):
    veh = VehicleParams()
    path, ls = parking_path(n_cusps, veh)
    r = track(
        path, vehicle=veh, local_start=ls, disturbance=DisturbanceConfig.profile(profile), seed=3
    )
    _check(r, REFERENCE[f"synthetic-{n_cusps}/{profile}"])


@pytest.mark.slow
@pytest.mark.parametrize("profile", ["paper", "noisy", "none"])
def test_7m_bottom_seed0_bit_for_bit(planners, profile):
    sc = planners["7m-bottom"].scenario
    pl = planners["7m-bottom"].plan()
    r = track(
        pl.path,
        vehicle=sc.vehicle,
        controller=sc.controller,
        plant=sc.plant,
        disturbance=DisturbanceConfig.profile(profile),
        seed=0,
        local_start=pl.local_start,
    )
    _check(r, REFERENCE[f"7m-bottom/{profile}"])
    # and the values to 1e-12 (today's main: 0.0069 m / 0.0027 rad on "paper")
    ref = REFERENCE[f"7m-bottom/{profile}"]
    assert r.metrics["rmse_lat_m"] == pytest.approx(float.fromhex(ref["rmse_lat"]), abs=1e-12)
