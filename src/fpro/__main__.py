"""``python -m fpro`` runs the command line."""

from fpro.cli import main

main()
