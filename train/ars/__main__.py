"""``python -m train.ars``: the command line of :mod:`train.ars.cli`."""

from train.ars.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
