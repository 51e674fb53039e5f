"""Subcommands of `concretize`; each module defines `register(subparsers)`."""
