"""Skills: the non-blocking actions a world offers for the ASP action names of a domain."""

from kejia_bt.skills.base import Skill, SkillRegistry, SkillStatus, parse_action

__all__ = ["Skill", "SkillRegistry", "SkillStatus", "parse_action"]
