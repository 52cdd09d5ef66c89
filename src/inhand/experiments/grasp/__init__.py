"""``grasp``: any registered hand closes on a held-out object, the hand-over lets go, it holds."""
