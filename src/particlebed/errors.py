"""Error types raised for bad user input."""


class ParameterError(ValueError):
    """A user-supplied parameter is invalid.

    The message is one line that names the parameter, the offending value and the allowed
    range; the CLI prints it and exits with status 2.
    """

    def __init__(self, parameter: str, value: object, allowed: str) -> None:
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        shown = value if isinstance(value, str) else repr(value)
        super().__init__(f"{parameter}: invalid value {shown}; allowed: {allowed}")


def check_range(
    parameter: str,
    value: float,
    low: float | None = None,
    high: float | None = None,
    *,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
    unit: str = "",
) -> float:
    """Return ``value`` as float if it lies in the range, else raise :class:`ParameterError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(parameter, value, "a number") from None
    if v != v:  # NaN
        raise ParameterError(parameter, value, "a finite number")
    ok = True
    if low is not None:
        ok &= v >= low if low_inclusive else v > low
    if high is not None:
        ok &= v <= high if high_inclusive else v < high
    if not ok:
        lo = "" if low is None else f"{'>=' if low_inclusive else '>'} {low:g}{unit}"
        hi = "" if high is None else f"{'<=' if high_inclusive else '<'} {high:g}{unit}"
        raise ParameterError(parameter, value, " and ".join(s for s in (lo, hi) if s))
    return v
