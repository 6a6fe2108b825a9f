"""Bond clipping's own options (``rule = "bond-clip"``)."""

import math
from dataclasses import dataclass, field

from ...._validate import check_number


@dataclass(frozen=True)
class BondClipOptions:
    """Options of the bond-clip rule.

    Parameters
    ----------
    stop_margin_deg : float
        An avalanche stops at ``theta_stop - stop_margin_deg`` (default 2°; without a gap the rule cycles,
        docs/model.md), ``0 <= stop_margin_deg < theta_stop``.

    Examples
    --------
    >>> BondClipOptions().stop_margin_deg
    2.0
    """

    stop_margin_deg: float = field(
        default=2.0,
        metadata={"help": "2D bond-clip rule: avalanches stop this far below theta_stop, degrees (default 2)"},
    )

    def __post_init__(self):
        margin = check_number("stop_margin_deg", self.stop_margin_deg, 0.0, math.inf, unit="degrees")
        object.__setattr__(self, "stop_margin_deg", margin)

    def check(self, params):
        """These options, valid for ``params``: the margin must leave a stopping angle above 0."""
        check_number("stop_margin_deg", self.stop_margin_deg, 0.0, params.angles[1], high_open=True, unit="degrees")
        return self
