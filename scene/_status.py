"""Per-pixel fate of a backward-traced photon, shared by both renderers."""

import enum


class Status(enum.IntEnum):
    """Where the backward ray of a pixel ends.

    An IntEnum: the renderers' int32 status arrays hold these codes.

    SPHERE: lands on the sky sphere (landing direction is meaningful).
    HOLE: reaches r = R moving inward from an exterior, i.e. the photon came out of the
        hole's past (white-hole) horizon, never from the sky.
    OTHER_UNIVERSE: observer inside the horizon and photon Killing energy E <= 0: it
        crossed the horizon from the other exterior (thesis §4), not from ours.
    ESCAPE: the sphere lies inside the observer's radius and the ray misses it.
    MAX_STEPS: the integrator ran out of steps (a numerical outcome, counted, never hidden).
    """

    SPHERE = 0
    HOLE = 1
    OTHER_UNIVERSE = 2
    ESCAPE = 3
    MAX_STEPS = 4
