"""web.app: what ``softroom serve`` prints for the demo room; how it stops."""

from wsclient import Server, User

from web.app import demo_links
from web.settings import Settings
from wire import CLOSE_CODES


def test_the_demo_links_open_each_role_on_a_page_that_joins_as_that_role():
    # The trainee page always joins as a trainee; an observer watches on the dashboard.
    credentials = {"trainee": "T", "instructor": "I", "observer": "O"}
    text = demo_links(Settings(port=8123), "demo", credentials)
    links = dict(line.strip().split(": ", 1) for line in text.splitlines()[1:])
    links = {name: link.strip() for name, link in links.items()}
    assert links == {
        "trainee view": "http://127.0.0.1:8123/#room=demo&credentials=T",
        "dashboard": "http://127.0.0.1:8123/dashboard/#room=demo&credentials=I",
        "observer view": "http://127.0.0.1:8123/dashboard/#room=demo&role=observer&credentials=O",
    }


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
