"""The projection rule's own options (``rule = "projection"``, the default)."""

from dataclasses import dataclass, field

from ...._validate import check_choice

#: The projection rule's map of one line: its exact projection, or the paper's 1D rule.
LINE_MAPS = ("exact", "paper")


@dataclass(frozen=True)
class ProjectionOptions:
    """Options of the projection rule.

    Parameters
    ----------
    line_map : {"exact", "paper"}
        Each line is projected exactly (default), or relaxed by the paper's 1D rule (half-excess topples and
        backward propagation), which along one row is the 1D model.

    Examples
    --------
    >>> ProjectionOptions(line_map="paper")
    ProjectionOptions(line_map='paper')
    >>> ProjectionOptions(line_map="nearest")
    Traceback (most recent call last):
    ...
    sandspin._validate.ParameterError: line_map = 'nearest' is not allowed: choose one of exact, paper
    """

    line_map: str = field(
        default="exact",
        metadata={
            "help": "2D projection rule: exact (default) or the paper's 1D rule along each line",
            "choices": LINE_MAPS,
        },
    )

    def __post_init__(self):
        check_choice("line_map", self.line_map, LINE_MAPS)

    def check(self, params):
        """These options, valid for ``params`` (the projection has nothing that depends on the run)."""
        return self
