"""Robot colours shared by plots and recordings (RGB 0-255, matplotlib's tab10 order).

All ten tab10 colours: a cell of up to ten robots never shows two robots in one colour.
"""

COLORS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
          (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]
