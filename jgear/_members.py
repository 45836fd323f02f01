"""The names of the two members of a gear pair, in index order (0: pinion, 1: gear). No dependencies: the command
line's parser uses them without importing JAX."""

from .errors import CaseError

MEMBERS = ("pinion", "gear")


def member_index(member: str, where: str = "fault.member") -> int:
    """0 for the pinion, 1 for the gear; anything else is an error naming the key."""
    if member not in MEMBERS:
        raise CaseError(f"{where}: must be 'pinion' or 'gear', got {member!r}")
    return MEMBERS.index(member)
