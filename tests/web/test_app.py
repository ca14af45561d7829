"""web.app: what ``softroom serve`` prints for the demo room."""

from web.app import demo_links
from web.settings import Settings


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
