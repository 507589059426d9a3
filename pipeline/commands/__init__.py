"""One module per ``aero2`` subcommand; each defines ``register(subparsers)``."""
