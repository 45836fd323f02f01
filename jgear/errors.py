"""Error types. Error text is API: it names the parameter (case-file key) and the bound."""


class JGearError(ValueError):
    """Base class of jgear's input errors."""


class GeometryError(JGearError):
    """Impossible or unsupported gear geometry; the message names the key and the bound."""


class CaseError(JGearError):
    """A case file that cannot be read: missing key, wrong type, TOML syntax error."""


class SainsotRangeWarning(UserWarning):
    """The Sainsot (2004) fillet-foundation fit is used outside its validity range."""
