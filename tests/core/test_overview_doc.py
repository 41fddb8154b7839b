"""docs/overview.md's command table is the map a new contributor uses to find a stage from its name: it must
list every command the CLI has, with the handler and config the CLI really uses."""

import re
from pathlib import Path

from tgt_dataset.cli import COMMANDS

DOC = Path(__file__).resolve().parents[2] / "docs" / "overview.md"
ROW = re.compile(r"^\| `tgt ([^`]+)` \| `([^`]+)` `([^`]+)` \| `configs/([^`]+)\.yaml` \|")


def test_the_overview_lists_every_command_with_its_handler_and_config():
    rows = {m[1]: (m[2], m[3], m[4]) for line in DOC.read_text().splitlines() if (m := ROW.match(line))}
    assert set(rows) == set(COMMANDS), f"commands missing from or unknown to the table: {set(rows) ^ set(COMMANDS)}"
    for name, (handler, config, *_rest) in COMMANDS.items():
        module, func = handler.split(":")
        path, fn, cfg = rows[name]
        assert (path, fn, cfg) == (module.replace(".", "/") + ".py", func, config), name
        assert (DOC.parents[1] / path).is_file() and (DOC.parents[1] / "configs" / f"{cfg}.yaml").is_file()
