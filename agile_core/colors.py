"""Robot colours shared by plots and recordings (RGB 0-255, matplotlib's tab10 order)."""

COLORS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75)]
