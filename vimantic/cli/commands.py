"""Every command of the `vimantic` CLI, registered on the one typer app."""

from vimantic.cli import app
from vimantic.cli.demo import demo
from vimantic.cli.ingest import ingest
from vimantic.cli.query import query
from vimantic.cli.replay import replay
from vimantic.cli.serve import serve
from vimantic.cli.simulate import simulate
from vimantic.cli.transfer import export, import_
from vimantic.cli.reason import reason
from vimantic.cli.refuse import refuse
from vimantic.plugins import discover as discover_plugins

app.command("serve")(serve)
app.command("demo")(demo)
app.command("simulate")(simulate)
app.command("ingest")(ingest)
app.command("query")(query)
app.command("export")(export)
app.command("import")(import_)
app.command("replay")(replay)
app.command("refuse")(refuse)

# Task plugins (entry-point group vimantic.plugins): `find`, `choose-robot`, `review`, `report`, `grid`, `path`, …
for _plugin in discover_plugins():
    for _name, _command in _plugin.load_commands():
        app.command(_name)(_command)
app.command("reason")(reason)
