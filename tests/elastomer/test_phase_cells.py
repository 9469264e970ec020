"""The cells of a phase diagram (stchaos.elastomer.phase_cells): seeds combined, classes counted."""

from stchaos.elastomer import phase_cells, phase_diagram
from stchaos.elastomer.phase_cells import MULTISTABLE, PENDING, class_counts, combine_cells


def _point(values, phase, seed=None, lambda1=None):
    return {"group": ",".join(f"{k}={v}" for k, v in values.items()), "values": values, "phase": phase,
            "seed": seed, "lambda1": lambda1, "lambda1_stderr": None if lambda1 is None else 0.1}


def test_cells_over_two_names_group_the_seeds_in_grid_order():
    points = [_point({"zeta1": z, "B": b, "seed": s}, ph, s) for (z, b, s), ph in zip(
        [(2.0, 1.0, 0), (2.0, 1.0, 1), (2.0, 4.0, 0), (2.0, 4.0, 1)],
        ["wavetrain", "oscillatory", PENDING, "homogeneous"])]
    cells = combine_cells(points, ["zeta1", "B", "seed"])
    assert [c["values"] for c in cells] == [{"zeta1": 2.0, "B": 1.0}, {"zeta1": 2.0, "B": 4.0}]
    assert [c["phase"] for c in cells] == [MULTISTABLE, "homogeneous"]  # a pending seed does not vote
    assert [c["complete"] for c in cells] == [True, False]
    assert cells[0]["groups"] == ["zeta1=2.0,B=1.0,seed=0", "zeta1=2.0,B=1.0,seed=1"]
    assert class_counts(cells) == {MULTISTABLE: 1, "homogeneous": 1}
    assert class_counts(points) == {"wavetrain": 1, "oscillatory": 1, PENDING: 1, "homogeneous": 1}


def test_without_a_varied_seed_every_point_is_its_own_cell():
    points = [_point({"zeta1": 2.0}, "segregated", 0, 0.3), _point({"zeta1": 4.0}, "chaotic", 0, 0.5)]
    cells = combine_cells(points, ["zeta1"])
    assert [(c["values"], c["phase"], c["lambda1"], c["seeds"]) for c in cells] == [
        ({"zeta1": 2.0}, "segregated", 0.3, [0]), ({"zeta1": 4.0}, "chaotic", 0.5, [0])]


def test_phase_diagram_still_exports_the_cell_names():
    for name in ("MULTISTABLE", "PENDING", "FAILED", "REPLICA", "combine_seeds"):
        assert getattr(phase_diagram, name) is getattr(phase_cells, name)
