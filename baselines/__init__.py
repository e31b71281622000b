"""The thesis controller as scripted baselines: see :mod:`js10_env.baselines.thesis`."""

from js10_env.baselines.thesis import BASELINES, BaselineVariant, ThesisPolicy, get_variant, thesis_action, variants_for

__all__ = ["BASELINES", "BaselineVariant", "ThesisPolicy", "get_variant", "thesis_action", "variants_for"]
