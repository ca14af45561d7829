"""web.app: what ``softroom serve`` prints for the demo room, and that its links join."""

from web.app import DEMO_INVITATIONS, demo_links


def test_the_demo_links_are_printed_one_a_line_by_what_they_open():
    links = {"trainee view": "http://h/#room=demo&class=T", "dashboard": "http://h/dashboard/#x"}
    text = demo_links(links, "demo")
    assert text.splitlines()[0] == "softroom: demo room 'demo' is open"
    printed = dict(line.strip().split(": ", 1) for line in text.splitlines()[1:])
    assert {name: url.strip() for name, url in printed.items()} == links


def test_the_demo_invites_a_class_of_trainees_an_instructor_and_an_observer():
    # The trainee page always joins as a trainee; an observer watches on the dashboard.
    assert DEMO_INVITATIONS["trainee view"][:2] == ("trainee", "class")
    assert DEMO_INVITATIONS["dashboard"][0] == "instructor"
    assert DEMO_INVITATIONS["observer view"][0] == "observer"
