"""intman.policies() and intman.worlds(): the registries the command line lists."""

import intman
from conftest import intman_cli


def test_policies_are_intman_policies_names(intman_exe):
    _, out, _ = intman_cli("policies", "--names")
    assert [p["name"] for p in intman.policies()] == out.split()


def test_policies_have_the_descriptions_of_intman_policies(intman_exe):
    _, out, _ = intman_cli("policies")
    for p in intman.policies():
        assert f"{p['name']:<8} {p['description']}" in out.splitlines()
        for key, what in p["parameters"].items():
            assert f"{key:>10}=  {what}" in out.splitlines()
    by_name = {p["name"]: p for p in intman.policies()}
    assert by_name["cml"]["needs_file"] and by_name["cml"]["runs_general_policy"]
    assert by_name["cmlcen"]["needs_file"] and not by_name["cmlcen"]["runs_general_policy"]
    assert not by_name["ttr"]["runs_general_policy"]


def test_worlds_are_intman_worlds(intman_exe):
    _, out, _ = intman_cli("worlds")
    listed = [line for line in out.splitlines() if line and not line.startswith(" ")]
    assert [f"{w['name']:<12} {w['description']}" for w in intman.worlds()] == listed
    by_name = {w["name"]: w for w in intman.worlds()}
    assert by_name["kinematic"]["batch"] and not by_name["kinematic"]["world_driven"]
    assert by_name["sumo-native"]["world_driven"] and by_name["sumo-native"]["backend"] == "sumo"
