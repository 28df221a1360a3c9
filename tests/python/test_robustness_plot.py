"""The Monte Carlo figure of ``eha-robustness`` (``eha_validation.robustness_plot``)."""

import math

from eha_validation import robustness_plot

HEADER = "controller,case,rate_Hz,label,bulk_modulus1_factor,max_e1_mm,max_e2_mm,stable,status\n"


def test_reads_the_worse_actuator_and_counts_failed_runs_as_infinite(tmp_path):
    csv = tmp_path / "montecarlo.csv"
    csv.write_text(
        HEADER
        + "cdob_backstepping,case2,10000,mc0,0.9,0.01,0.04,true,ok\n"
        + "cdob_backstepping,case2,10000,mc1,1.1,0.30,0.02,true,ok\n"
        + "cdob_backstepping,case2,10000,mc2,1.2,,,false,failed: configuration\n"
        + "hdob_backstepping,case2,1000,mc0,0.9,0.05,0.06,true,ok\n"
    )
    data = robustness_plot.load(csv)
    assert data[("case2", 10000.0)]["cdob_backstepping"][:2] == [0.04, 0.30]
    assert math.isinf(data[("case2", 10000.0)]["cdob_backstepping"][2])
    assert data[("case2", 1000.0)]["hdob_backstepping"] == [0.06]
    out = robustness_plot.figure(data, tmp_path / "fig.png")
    assert out.stat().st_size > 10_000


def test_feasible_plants_get_their_own_curve(tmp_path):
    csv = tmp_path / "montecarlo.csv"
    csv.write_text(
        "controller,case,rate_Hz,label,max_e1_mm,max_e2_mm,feasible\n"
        + "cdob_backstepping,case2,10000,mc0,0.01,0.04,true\n"
        + "cdob_backstepping,case2,10000,mc1,3.0,0.02,false\n"
    )
    data = robustness_plot.load(csv)
    assert data[("case2", 10000.0)]["cdob_backstepping"] == [0.04, 3.0]
    assert data[("case2", 10000.0)]["cdob_backstepping" + robustness_plot.FEASIBLE_SUFFIX] == [0.04]
    assert robustness_plot.figure(data, tmp_path / "fig.png").stat().st_size > 10_000


def test_the_capacity_bound_is_one_curve_over_the_plants(tmp_path):
    csv = tmp_path / "montecarlo.csv"
    csv.write_text(
        "controller,case,rate_Hz,label,max_e1_mm,max_e2_mm,bound_max_e1_mm,bound_max_e2_mm\n"
        + "cdob_backstepping,case2,10000,mc0,0.01,0.04,0,0\n"
        + "cdob_backstepping,case2,10000,mc1,3.0,0.02,2.5,0.1\n"
        + "hdob_backstepping,case2,10000,mc0,0.01,0.05,0,0\n"
        + "hdob_backstepping,case2,10000,mc1,3.1,0.02,2.5,0.1\n"
    )
    data = robustness_plot.load(csv)
    # Per plant (the larger actuator), once, whatever the number of controllers.
    assert data[("case2", 10000.0)][robustness_plot.BOUND] == [0.0, 2.5]
    assert robustness_plot.figure(data, tmp_path / "fig.png").stat().st_size > 10_000
