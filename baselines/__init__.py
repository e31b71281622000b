"""The thesis controller as scripted baselines, and the servo tier: see :mod:`js10_env.baselines.thesis`."""

from js10_env.baselines.thesis import (
    BASELINES,
    BaselineVariant,
    ServoVariant,
    ThesisPolicy,
    ZeroResidualPolicy,
    get_variant,
    servo_variant_for,
    thesis_action,
    variants_for,
)

__all__ = [
    "BASELINES", "BaselineVariant", "ServoVariant", "ThesisPolicy", "ZeroResidualPolicy", "get_variant", "servo_variant_for",
    "thesis_action", "variants_for",
]  # fmt: skip
