"""Problem names: tethernet-v0, tethernet-PRESET and the test functions NAME-dD."""

import numpy as np
import pytest

from benchmarks.problems import canonical_name, describe, get_problem, parse_problems


def test_test_function_names():
    assert parse_problems(" Ellipsoid-10d, ackley-3d ") == ("ellipsoid-10d", "ackley-3d")
    problem = get_problem("rosenbrock-4d")
    assert problem.dim == 4 and float(problem(np.ones((1, 4)))[0]) == 0.0
    info = describe("griewank-7d")
    assert info.dim == 7 and info.f_opt == 0.0 and info.configuration["kind"] == "test-function"


def test_tethernet_names_and_configuration():
    info = describe("tethernet-v0")
    assert info.f_opt is None and info.dim == 5
    assert info.configuration["preset"] == "chen2019"
    assert "config" in info.configuration and len(info.key) == 16
    problem = get_problem("TetherNet-v0")
    assert problem.name == "tethernet-v0" and problem.dim == 5
    assert canonical_name("tethernet-chen2019-coarse") == "tethernet-chen2019-coarse"
    assert describe("tethernet-chen2019-coarse").key != info.key


@pytest.mark.parametrize(
    "bad", ["", "nosuch-3d", "ellipsoid", "ellipsoid-0d", "tethernet-v1", "tethernet-nopreset", 3]
)
def test_unknown_problems_are_value_errors(bad):
    with pytest.raises(ValueError, match="problem"):
        parse_problems([bad]) if not isinstance(bad, str) or bad else parse_problems(bad)


def test_repeated_problem_is_refused():
    with pytest.raises(ValueError, match="more than once"):
        parse_problems("sphere-2d,SPHERE-2d")


def test_robust_problem_is_the_robust_env_on_common_launches():
    import gymnasium as gym

    import tethernet_gym  # noqa: F401 - registers the environments
    from benchmarks.tethernet_problems import ROBUST_LAUNCHES, ROBUST_RESET_SEED

    info = describe("TetherNetRobust-v0")
    assert info.dim == 5 and info.f_opt is None
    assert info.configuration["n_launches"] == ROBUST_LAUNCHES
    assert info.key != describe("tethernet-v0").key
    problem = get_problem("tethernetrobust-v0")
    designs = np.array([[0.5, 2.29, 7.67, 7.8, 4.91], np.zeros(5)])
    values = problem(designs)
    # the same launches for every design: a second call and a lone evaluation agree exactly
    assert np.array_equal(values, problem(designs[::-1])[::-1])
    env = gym.make("TetherNetRobust-v0", n_launches=ROBUST_LAUNCHES)
    for x, value in zip(designs, values, strict=True):
        env.reset(seed=ROBUST_RESET_SEED)
        _, reward, *_, step_info = env.step(x)  # float64 action: simulated as given
        assert value == -reward == -np.mean(step_info["de_launches"])
    assert values[0] < values[1]  # x* beats the uncontrolled net on the launch mean too


def test_tethernet_instances_layout_and_specs():
    """Instances are other launches, the 25-D layout has 25 stiffnesses, and every spec is
    frozen data that rebuilds its problem."""
    import dataclasses

    from benchmarks.problems import get_spec

    nominal, other = get_spec("tethernet-v0"), get_spec("tethernet-v0-i3")
    assert nominal.instance == 0 and other.instance == 3 and other.key != nominal.key
    launch = other.configuration["overrides"]
    assert launch["launch_speed"] != 20.0 and 18.0 <= launch["launch_speed"] <= 22.0
    assert get_spec("tethernet-v0-i3").configuration == other.configuration  # deterministic
    assert get_spec("tethernet25-v0").dim == 25 and get_spec("tethernet25-v0").sense == "-de"
    with pytest.raises(dataclasses.FrozenInstanceError):
        nominal.dim = 6
    assert get_problem("tethernet-v0-i3").name == "tethernet-v0-i3"
    with pytest.raises(ValueError, match="instance must be between 0 and 9999"):
        get_spec("tethernet-v0-i10000")


def test_the_nominal_heldout_set_is_start_noise_at_the_nominal_launch(x_star):
    """The held-out scorer of tethernet-v0: K launches at the nominal speed and angle (zero
    spreads) with their own start-noise seeds, drawn from the held-out seed; fails if it
    perturbed the launch, or used the training start noise."""
    import gymnasium as gym

    import tethernet_gym  # noqa: F401 - registers the environments
    from benchmarks.problems import get_spec
    from benchmarks.tethernet_problems import HELDOUT_SEED

    scorer = get_spec("tethernet-v0").heldout(2, HELDOUT_SEED)
    value = float(scorer(x_star[None, :])[0])
    env = gym.make(
        "TetherNetRobust-v0",
        n_launches=2,
        speed_spread=0.0,
        angle_spread_deg=0.0,
        stiffness_spread=0.0,
        disable_env_checker=True,
    )
    env.reset(seed=HELDOUT_SEED)
    _, reward, *_, info = env.step(x_star)
    assert value == -reward
    assert (info["launch_speeds"] == 20.0).all() and (info["launch_angles_deg"] == 45.0).all()
    training = float(get_problem("tethernet-v0")(x_star[None, :])[0])
    assert value != training and abs(value - training) < 10  # other noise, same design


def test_problems_lists_name_dimension_cost_and_heldout(capsys):
    import json

    from benchmarks.cli import main

    assert main(["problems", "--json"]) == 0
    listed = {p["name"]: p for p in json.loads(capsys.readouterr().out)["problems"]}
    assert listed["tethernet25-v0"]["dim"] == 25 and listed["tethernet-v0"]["dim"] == 5
    assert listed["tethernetrobust-v0"]["cost"].startswith("8 deployments")
    assert listed["noisy-ellipsoid-10d"]["heldout"] == "the noise-free value"
    assert listed["tethernet-v0"]["value"].startswith("-de (m)")


def test_every_listed_problem_builds():
    """``tethernetrobust-chen2019-v2-xstar`` was listed but refused to build (its preset's
    step exceeded the stability bound under the robust launch scatter), so every run on it
    failed and ``problems --measure`` aborted: every problem the listing offers must build."""
    from benchmarks.problems import get_spec, listing

    for entry in listing():
        problem = get_spec(entry["name"]).build()
        assert problem.dim == entry["dim"], entry["name"]


def test_measure_lists_a_problem_that_refuses_instead_of_aborting(capsys, monkeypatch):
    """``problems --measure`` stopped at the first problem that refused to build (exit 2, no
    listing): a refusal is now a row of the listing, the others are still measured."""
    from benchmarks import commands
    from benchmarks.cli import main

    def seconds(name):
        if name == "tethernet-v0":
            raise ValueError("dt: the time step exceeds the stability bound")
        return 0.5

    monkeypatch.setattr(commands, "_seconds_per_evaluation", seconds)
    assert main(["problems", "--measure"]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines() if line}
    assert "refused: dt: the time step exceeds" in lines["tethernet-v0"]
    assert "0.5 s" in lines["tethernetrobust-v0"]
