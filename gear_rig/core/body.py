"""The flexible gear body: web (Mindlin plate) and rim (curved Timoshenko beam) on the shaft."""
from __future__ import annotations

from .errors import ModelError


def add_flexible_body(cfg, dm, asm, gear_node):
    """Add web and rim nodes, matrices and joints (not built yet: use --model rgm)."""
    raise ModelError("--model elastic/dem: the flexible gear body is not available in this "
                     "version; allowed: --model rgm")
