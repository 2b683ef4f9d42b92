"""Quick start: simulate a survey of the shipped lab pipe, detect its echoes, localize the robot.

Run from the repository root: python python/examples/quickstart.py
"""

import numpy as np

import echopipe

net = echopipe.Network.from_file("networks/lab.toml")
ir = net.impulse_response(9.0)
strongest = np.argsort(-np.abs(ir.arrivals["amplitude"]))[:3]
print("strongest arrivals at 9 m:", np.round(ir.arrivals["distance_m"][strongest], 2), "m")

survey = echopipe.simulate(net, seed=1, sigma_u_m=0.5)
echoes = echopipe.detect(survey)
result = echopipe.localize(survey, echoes, algorithm="echo-slam")
error = np.abs(result.x_m - survey.true_x_m)
print(f"{len(result.x_m)} poses, error rate {result.metrics['error_rate']:.3f}, median error {np.median(error):.3f} m")
print(f"within 2 sigma: {np.mean(error <= 2 * result.sigma_m):.2f}")
