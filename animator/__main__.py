"""`python -m animator` is the `animator` command."""
from animator.cli import run

run()
