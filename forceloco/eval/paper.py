"""The paper's reported numbers, for the side-by-side column of the report."""

FORCE_TEMPORAL_MEAN_RANGE_N = (1.44, 2.83)  # Q1, Fig. 3
TRACKING_REDUCTIONS = {  # Q2, Fig. 8: 1 − E_ours / E_base
    ("vel", "dr"): 0.216,
    ("ori", "dr"): 0.465,
    ("vel", "ia"): 0.151,
    ("ori", "ia"): 0.370,
}
SWEEP_ROBOTS = 4096  # robots per sweep condition (§IV-B)
SURVIVAL_ROBOTS = 1024  # robots per Table IV case
SURVIVAL = {  # Table IV, fraction of SURVIVAL_ROBOTS
    "oracle": {"x": 1.0, "y": 1.0, "z": 0.8408},
    "ours": {"x": 1.0, "y": 1.0, "z": 0.8379},
    "ia": {"x": 0.5225, "y": 0.8477, "z": 0.6904},
    "dr": {"x": 0.9473, "y": 0.4404, "z": 0.6611},
}
SURVIVAL_MEAN = {"ours": 0.9460, "dr": 0.6829}
PAYLOAD_STEADY_Z_N = -45.9  # hardware, 5 kg dumbbell, reference −49 N (Fig. 4)
PULL_STEADY_N = {"x": -39.7, "y": -50.1}  # hardware, references −41 / −45 N (Fig. 5)
RESPONSE_TIME_S = 1.0  # ≈ 1 s on hardware
PAYLOAD_WALK = {  # hardware, 8.5 kg (Fig. 6)
    "dr": {"height_at_3s_m": 0.240, "pitch_at_7p5s_deg": -11.3},
    "ours": {"height_at_3s_m": 0.259, "pitch_at_7p5s_deg": -3.3},
}
