"""``python -m potgame_campaign``: see :mod:`potgame_campaign.cli`."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
