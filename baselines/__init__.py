"""The thesis controller as scripted baselines: see :mod:`baselines.thesis`."""

from baselines.thesis import BASELINES, BaselineVariant, ThesisPolicy, get_variant, thesis_action, variants_for

__all__ = ["BASELINES", "BaselineVariant", "ThesisPolicy", "get_variant", "thesis_action", "variants_for"]
