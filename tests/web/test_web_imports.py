"""web loads without the tools (docs/decisions/packaging.md): the server's wheel lacks them."""

import subprocess
import sys

TOOLS = ("bench", "loadtest", "studies", "cli", "matplotlib", "skfem")


def test_web_imports_none_of_the_tools():
    code = (
        "import sys, web.app, web.api, web.socket, web.settings, web.commands\n"
        f"print(','.join(m for m in {TOOLS!r} if m in sys.modules))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == ""
