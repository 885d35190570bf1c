"""SI Fig. [Triple_quench]: alpha0 = 7.77e-6, then 4 alpha0 (960 s), then 16 alpha0 (1100 s).

A: R_i(t) coloured by the protocol segment of cavitation with the reduced model's generations;
B: the radius distribution at t_final. The SI prints no switch times; the preset's choice is
documented in :mod:`elastocav.presets`. Drawn by :func:`elastocav.paper_figures.fig5.draw_quench`.
"""

from __future__ import annotations

from pathlib import Path

from elastocav.paper_figures.fig5 import draw_quench

__all__ = ["main"]


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw the figure into ``out`` (PNG, PDF, CSV of the histogram, JSON); returns the PNG path."""
    return draw_quench("si_triple_quench", "si_triple_quench", quick, out)


if __name__ == "__main__":  # pragma: no cover
    print(main())
