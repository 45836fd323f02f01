"""Naming things in error messages: file content described without quoting it (a file named by mistake may hold
anything), parameters by the name the caller knows them by."""


def describe_text(cell: str) -> str:
    """What a piece of text holds, without its content: its length and the kinds of characters in it."""
    kinds = [w for w, test in (("letters", str.isalpha), ("digits", str.isdigit), ("spaces", str.isspace))
             if any(test(c) for c in cell)]
    if any(not (c.isalnum() or c.isspace()) for c in cell):
        kinds.append("other characters")
    return f"{len(cell)} characters: {', '.join(kinds)}" if cell else "empty"


def parameter_name(where: str, key: str) -> str:
    """A parameter's name in an error message: ``key`` under the prefix ``where`` (``"acquire."`` → ``acquire.key``;
    the command line's ``"--"`` → ``--sample-rate`` for ``sample_rate``)."""
    return where + (key.replace("_", "-") if where == "--" else key)
