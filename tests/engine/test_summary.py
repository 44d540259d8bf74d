"""The one-line run summary says which verdict check failed."""
from pipeline.summary import describe_checks, human_result


def test_a_failed_press_names_its_checks_in_phase_order():
    checks = {"functional_travel_fraction": 0.003, "gravity_6dir": False, "held_2s": False,
              "gravity": {"identity": True, "z_pi": False, "x_+pi/2": False},
              "lifted": True, "pressed": False}
    assert describe_checks(checks) == ("lifted yes, held 2s no, gravity 1/3 directions, "
                                       "pressed no, functional travel 0 %")
    line = human_result({"sim": {"success": False, "checks": checks}})[0]
    assert line.startswith("sim: success=False (lifted yes, held 2s no")


def test_a_record_without_checks_keeps_the_short_line():
    assert human_result({"sim": {"success": True}}) == ["sim: success=True"]
    assert describe_checks({"in_place": True, "rotation_deg": 41.26}) == (
        "in place yes, rotation deg 41.3")
