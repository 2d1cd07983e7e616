"""Units of a pair of mesh files: guessed from their size when not given, and checked for plausibility (pure)."""

from __future__ import annotations

from agile_cad.meshes import MeshError

SCALE_TO_M = {"mm": 1e-3, "m": 1.0}

# Parts a robot assembles: an insert from 0.5 mm to 1 m long, a part from 1 mm to 2 m across.
INSERT_RANGE_M = (0.5e-3, 1.0)
PART_RANGE_M = (1e-3, 2.0)
# A pair whose larger extent, in file units, is at least this is in millimetres when units are "auto"
# (in metres it would be a 3 m product); below it, metres (in millimetres a 3 mm one).
AUTO_MM_FROM = 3.0


def guess_units(part_extent: float, insert_extent: float) -> str:
    """"mm" or "m" from the largest extents of the part and the insert, in file units."""
    return "mm" if max(part_extent, insert_extent) >= AUTO_MM_FROM else "m"


def check_units(units: str, part_file, part_extent: float, insert_file, insert_extent: float) -> None:
    """A 10 m peg or a 0.02 mm hole is a unit error: say so, with the units that would fit."""
    scale = SCALE_TO_M[units]
    other = "m" if units == "mm" else "mm"
    for what, path, extent, (lo, hi) in (("insert", insert_file, insert_extent, INSERT_RANGE_M),
                                        ("part", part_file, part_extent, PART_RANGE_M)):
        size_m = extent * scale
        if not lo <= size_m <= hi:
            fits = lo <= extent * SCALE_TO_M[other] <= hi
            raise MeshError(
                f"{path}: unit error? the {what} is {size_m * 1e3:.6g} mm across with --units {units} "
                f"(expected {lo * 1e3:g} mm to {hi * 1e3:g} mm)"
                + (f"; the file looks like {other}: pass --units {other}" if fits else "; check the file's scale")
            )
