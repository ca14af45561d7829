"""web.app: what ``softroom serve`` prints for the demo room, and how it stops."""

from wsclient import Server, User

from web.app import DEMO_INVITATIONS, demo_links
from wire import CLOSE_CODES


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


async def test_a_stopping_server_closes_its_rooms_clients_with_4010_not_1012(settings):
    # SIGTERM sets should_exit, as here; uvicorn closed the sockets with 1012 before the
    # app's shutdown could close its rooms (issue 16).
    running = Server(settings)
    await running.__aenter__()
    room = await running.create_room()
    trainee = await User(running, room, name="ana").connect()
    observer = await User(running, room, role="observer", name="obs").connect()
    await running.__aexit__(None, None, None)
    assert await trainee.wait_closed() == CLOSE_CODES["server_shutdown"]
    assert await observer.wait_closed() == CLOSE_CODES["server_shutdown"]
