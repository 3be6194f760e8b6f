"""EDCA access categories with the IEEE 802.11p (OCB, 10 MHz) parameters."""

from __future__ import annotations

from dataclasses import dataclass

from cosim.net.phy import SIFS_S, SLOT_S


@dataclass(frozen=True, slots=True)
class AccessCategory:
    """Contention parameters of one EDCA access category.

    Attributes
    ----------
    name : str
        ``"AC_BK"``, ``"AC_BE"``, ``"AC_VI"`` or ``"AC_VO"``.
    aifsn : int
        Arbitration inter-frame space number (slots after SIFS).
    cw_min : int
        Minimum contention window (slots); broadcast frames always use it.
    cw_max : int
        Maximum contention window (slots); unused for broadcast (no retries), kept for reference.
    """

    name: str
    aifsn: int
    cw_min: int
    cw_max: int

    @property
    def aifs_s(self) -> float:
        """``AIFS = SIFS + AIFSN · slot`` (s)."""
        return SIFS_S + self.aifsn * SLOT_S


ACCESS_CATEGORIES: dict[str, AccessCategory] = {
    ac.name: ac
    for ac in (
        AccessCategory("AC_BK", 9, 15, 1023),
        AccessCategory("AC_BE", 6, 15, 1023),
        AccessCategory("AC_VI", 3, 7, 15),
        AccessCategory("AC_VO", 2, 3, 7),
    )
}


def access_category(name: str) -> AccessCategory:
    """Look up an access category by name.

    Raises
    ------
    ValueError
        If ``name`` is not one of ``AC_BK``, ``AC_BE``, ``AC_VI``, ``AC_VO``.
    """
    found = ACCESS_CATEGORIES.get(name)
    if found is None:
        raise ValueError(
            f"access_category must be one of {', '.join(ACCESS_CATEGORIES)}; got {name!r}"
        )
    return found
