"""Paths shared by the core tests."""
import os

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NIKOLA = os.path.join(REPO, "config", "nikola.yaml")
EXPRESSIONS = os.path.join(REPO, "config", "expressions.yaml")
TINY = os.path.join(REPO, "test", "fixtures", "robots", "tiny_face.yaml")
