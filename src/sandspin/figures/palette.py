"""Colours that stay apart for colour-blind readers: the Okabe–Ito palette (Okabe and Ito, "Color Universal
Design", 2008), which Wong (Nature Methods 8, 441 (2011)) recommends for figures.

Series that share a plot also differ in line style or marker, so that no reader needs the colour alone.

Examples
--------
>>> OKABE_ITO["bluish green"], len(OKABE_ITO)
('#009E73', 8)
"""

#: The eight colours by name.
OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky blue": "#56B4E9",
    "bluish green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish purple": "#CC79A7",
}
