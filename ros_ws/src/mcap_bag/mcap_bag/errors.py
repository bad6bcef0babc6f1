"""The exception types the command-line tools turn into a one-line error message."""


class BagError(Exception):
    """A bag that cannot be read or written as asked (bad path, corrupt file, unknown type)."""


class UsageError(BagError):
    """The command line asks for something impossible (bad option value, bad regex); exit 2."""


class StorageError(BagError):
    """Writing the bag failed (disk full, file-size limit, I/O error); the recording stopped."""
