"""The control benchmark's command line (experiments.bench_control): choices checked up front."""

import pytest

from experiments import bench_control


def test_the_ddpg_setup_gets_the_given_policy_and_the_others_none():
    setups = bench_control._setups(("cmpc", "ddpg"), "course", "checkpoints/ddpg_local.pt")
    assert [s.controller_params for s in setups] == [{}, {"checkpoint":
                                                          "checkpoints/ddpg_local.pt"}]
    assert [s.controller_params for s in bench_control._setups(("ddpg",), "convex")] == [{}]


@pytest.mark.parametrize(("argv", "named"), [
    (["--controllers", "ddpg", "--checkpoint", "no/such/policy.pt"],
     "--checkpoint no/such/policy.pt: no such file"),
    (["--controllers", "cmpc,nope"], "unknown controller(s) ['nope']"),
])
def test_a_bad_choice_is_refused_before_anything_runs(capsys, argv, named):
    with pytest.raises(SystemExit) as err:
        bench_control.main(argv)
    assert err.value.code == 2
    assert named in capsys.readouterr().err


def test_without_the_suite_the_header_says_so_and_names_no_seeds(capsys):
    code = bench_control.main(["--no-suite", "--course-episodes", "0", "--hard-episodes", "0",
                               "--wooden-episodes", "0"])
    out = capsys.readouterr().out
    assert code == 0
    assert "skipped (--no-suite)" in out.splitlines()[0] and "seed(s)" not in out
