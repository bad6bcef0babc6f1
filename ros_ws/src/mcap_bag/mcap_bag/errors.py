"""The one exception type the command-line tools turn into a one-line error message."""


class BagError(Exception):
    """A bag that cannot be read or written as asked (bad path, corrupt file, unknown type)."""
