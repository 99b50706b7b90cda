"""``python -m msl_localization.locbench`` = ``msl-locbench``."""

from msl_localization.locbench.cli import main_cli

main_cli()
