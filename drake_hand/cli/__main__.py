"""`python -m drake_hand.cli`: the same as the `drake-hand` command."""

from drake_hand.cli import main

main()
