"""One module per `gbc` subcommand; see gbc_bringup.cli."""
