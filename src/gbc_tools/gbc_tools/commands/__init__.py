"""One module per `gbc` subcommand; see gbc_tools.cli."""
