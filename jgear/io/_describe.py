"""Describing file content in error messages without quoting it (a file named by mistake may hold anything)."""


def describe_text(cell: str) -> str:
    """What a piece of text holds, without its content: its length and the kinds of characters in it."""
    kinds = [w for w, test in (("letters", str.isalpha), ("digits", str.isdigit), ("spaces", str.isspace))
             if any(test(c) for c in cell)]
    if any(not (c.isalnum() or c.isspace()) for c in cell):
        kinds.append("other characters")
    return f"{len(cell)} characters: {', '.join(kinds)}" if cell else "empty"
