"""The README's figure: runs B and C side by side, as the paper's Fig. 3.

    python docs/data/readme_figure.py     # docs/data/reproduce/{B,C}.nc -> docs/figures/readme_spacetime_B_C.png
"""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from bandsim.plots import plot_spacetime_panels

ROOT = Path(__file__).resolve().parents[2]


def main() -> int:
    runs = {r: xr.open_dataset(ROOT / "docs" / "data" / "reproduce" / f"{r}.nc").load() for r in ("B", "C")}
    panels = [("run B: every μ = 0.6", runs["B"]), ("run C: μ_SS = 0.3, μ_LL = 0.6", runs["C"])]
    path = plot_spacetime_panels(panels, ROOT / "docs" / "figures" / "readme_spacetime_B_C.png",
                                 title="c_s(z, t) at the paper's size (40 cm drum, 13,050 grains; paper Fig. 3)")
    print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
