"""Command-line interface: parses and validates options, calls the public API, prints results."""
