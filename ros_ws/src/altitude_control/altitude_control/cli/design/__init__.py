"""``altitude_design``'s subcommands, one module each (``add_parser(sub)`` registers it)."""
