"""``python -m potgame_campaign``: see :mod:`potgame_campaign.cli`."""
import sys

from .cli import main

sys.exit(main())
