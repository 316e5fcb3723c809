"""Tests of gyroblock.cli.recommend_commands: ``gyroblock recommend`` prints gb.recommend's recommendation."""

import json

import numpy as np

import gyroblock as gb
from gyroblock.cli import COMMANDS, main


def run_cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_recommend_json_is_the_api_record(capsys):
    rc, out, _ = run_cli(capsys, "recommend", "40", "--settling", "0.012", "--runs", "1", "--json")
    assert rc == 0 and "recommend" in COMMANDS
    rec = json.loads(out)
    api = gb.recommend(40.0, settling_s=0.012, runs=1)
    assert rec == json.loads(json.dumps(api.as_dict()))
    assert rec["settling_time_s"] <= 0.012 and rec["mounting_verdict"] == "mountable"
    np.testing.assert_allclose(rec["N3"], gb.dcm(rec["theta3_deg"]), atol=1e-12)


def test_recommend_text_and_a_block_without_design(capsys):
    rc, out, _ = run_cli(capsys, "recommend", "40", "--settling", "0.012", "--runs", "1")
    th3 = gb.recommend(40.0, settling_s=0.012, runs=1).theta3_deg  # the J-optimal or the front-designed block
    assert rc == 0 and f"mount gyro 3 at theta3 = ({th3[0]:.4f}" in out and "estimator: " in out and "why: " in out
    rc, out, _ = run_cli(capsys, "recommend", "180", "--runs", "1")
    assert rc == 1 and "no design at theta^2_1 = 180 deg" in out
