"""One module per ``percscore`` subcommand (see ``percscore.cli.main``)."""
