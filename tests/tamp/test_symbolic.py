"""The PDDL domain, the grounder and our forward search, on plain symbolic problems."""

import pytest

from optimus_tamp.symbolic.domain import load_domain
from optimus_tamp.symbolic.grounding import COST_SCALE, Problem, ground_task
from optimus_tamp.symbolic.search import SearchConfig, astar


def test_domain_parses():
    domain = load_domain()
    assert {a.name for a in domain.actions} == {"move_free", "move_holding", "pick", "place"}
    assert domain.derived_predicates == {"On", "Holding", "Free", "PickBlocked", "PlaceBlocked"}
    assert {"Kin", "Grasp", "Supported", "FreeMotion"} <= domain.static_predicates
    assert domain.action("move_free").cost.function == "move-cost"
    assert domain.action("pick").cost.constant == 1.0


def blocks_problem(stacked_on_base: str | None = None, goal=(("On", "b", "a"),)) -> Problem:
    """Two blocks on a table with one grasp, one table placement and one stacking pose each.

    Configurations are real here, with a joint-distance cost per pair.
    """
    objects = {"a": "movable", "b": "movable", "c": "movable", "table": "surface"}
    static, init = {("IsSurface", "table"), ("Pose", "table", "pt")}, set()
    init |= {("AtPose", "table", "pt"), ("HandEmpty",), ("CanMove",), ("AtConf", "q0")}
    objects |= {"pt": "pose", "q0": "conf"}
    static.add(("Conf", "q0"))
    conf_position = {"q0": 0.0}
    for i, block in enumerate("abc"):
        grasp, p_init, p_table = f"g_{block}", f"p0_{block}", f"pt_{block}"
        objects |= {grasp: "grasp", p_init: "pose", p_table: "pose"}
        static |= {("Grasp", block, grasp), ("Pose", block, p_init), ("Pose", block, p_table)}
        static |= {("Supported", block, p_table, "table", "pt")}
        init.add(("AtPose", block, p_init))
        conf_position[f"q_{block}0"] = 1.0 + i
        conf_position[f"q_{block}t"] = 5.0 + i
    static |= {("Supported", "a", "p0_a", "table", "pt"), ("Supported", "b", "p0_b", "table", "pt")}
    if stacked_on_base == "c":
        static.add(("Supported", "c", "p0_c", "a", "p0_a"))
    else:
        static.add(("Supported", "c", "p0_c", "table", "pt"))
    # Two ways to put b on a; the second needs a far-away configuration.
    objects |= {"p_ba": "pose", "p_ba_far": "pose"}
    static |= {("Pose", "b", "p_ba"), ("Supported", "b", "p_ba", "a", "p0_a")}
    static |= {("Pose", "b", "p_ba_far"), ("Supported", "b", "p_ba_far", "a", "p0_a")}
    conf_position["q_ba"] = 3.5
    conf_position["q_ba_far"] = 9.0
    kin = {
        ("a", "p0_a"): "q_a0",
        ("a", "pt_a"): "q_at",
        ("b", "p0_b"): "q_b0",
        ("b", "pt_b"): "q_bt",
        ("b", "p_ba"): "q_ba",
        ("b", "p_ba_far"): "q_ba_far",
        ("c", "p0_c"): "q_c0",
        ("c", "pt_c"): "q_ct",
    }
    for (block, pose), conf in kin.items():
        objects[conf] = "conf"
        static |= {("Conf", conf), ("Kin", block, pose, f"g_{block}", conf)}
    confs = list(conf_position)
    static |= {("FreeMotion", q1, q2) for q1 in confs for q2 in confs if q1 != q2}
    for block in "abc":
        mine = [q for (b, _), q in kin.items() if b == block]
        static |= {
            ("HoldingMotion", q1, q2, block, f"g_{block}") for q1 in mine for q2 in mine if q1 != q2
        }

    def cost(function, arguments):
        q1, q2 = arguments
        return abs(conf_position[q1] - conf_position[q2])

    return Problem(objects, static, init, goal, cost_function=cost)


@pytest.mark.parametrize("heuristic", ["ff", "add"])
def test_search_finds_the_cheapest_stack(heuristic):
    task = ground_task(load_domain(), blocks_problem())
    result = astar(task, SearchConfig(heuristic=heuristic, weight=1.0))
    assert result.solved
    assert [a.name for a in result.plan] == ["move_free", "pick", "move_holding", "place"]
    assert result.plan[1].arguments[:2] == ("b", "p0_b")
    assert result.plan[3].arguments[1] == "p_ba"  # not the far placement
    # 2 (q0 -> q_b0) + 1.5 (q_b0 -> q_ba) of motion, plus a pick and a place.
    assert result.cost == round(3.5 * COST_SCALE) + 2 * COST_SCALE


def test_cost_bound_prunes_plans_that_are_not_cheaper():
    task = ground_task(load_domain(), blocks_problem())
    best = astar(task, SearchConfig(weight=1.0))
    bounded = astar(task, SearchConfig(weight=1.0), cost_bound=best.cost)
    assert not bounded.solved and bounded.status == "bound"
    assert astar(task, SearchConfig(weight=1.0), cost_bound=best.cost + 1).solved


def test_derived_free_forces_clearing_a_covered_block():
    """With c on a, a is not Free: before b can go on a, c must come off."""
    task = ground_task(load_domain(), blocks_problem("c"))
    state = task.init
    assert ("On", "c", "a") in task.atoms(state) and ("Free", "a") not in task.atoms(state)
    result = astar(task, SearchConfig(weight=1.0))
    assert result.solved
    picks = [a.arguments[0] for a in result.plan if a.name == "pick"]
    assert picks == ["c", "b"]
    # The plan really works under the grounded semantics.
    for action in result.plan:
        assert (state & action.pre_mask) == action.pre_mask and not state & action.neg_mask
        state = task.successor(state, action)
    assert task.is_goal(state)


def test_learnt_blockers_make_the_plan_clear_them_first():
    """BlocksPick(c, p0_c, b, p0_b): while c sits at p0_c, b cannot be picked at p0_b."""
    problem = blocks_problem()
    problem.static_facts.add(("BlocksPick", "c", "p0_c", "b", "p0_b"))
    result = astar(ground_task(load_domain(), problem), SearchConfig())
    assert result.solved
    picks = [a.arguments[0] for a in result.plan if a.name == "pick"]
    assert picks == ["c", "b"]


def test_unreachable_goal_is_reported_unsolvable():
    # b cannot be on c: there is no such placement.
    task = ground_task(load_domain(), blocks_problem(goal=(("On", "b", "c"),)))
    result = astar(task, SearchConfig())
    assert not result.solved and result.status == "unsolvable"


def test_unknown_heuristic_is_rejected():
    task = ground_task(load_domain(), blocks_problem())
    with pytest.raises(ValueError, match="heuristic"):
        astar(task, SearchConfig(heuristic="lmcut"))
