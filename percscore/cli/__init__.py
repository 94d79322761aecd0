"""The ``percscore`` command line.  One module per subcommand in ``commands/``."""
