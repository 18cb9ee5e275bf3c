"""Build the FMUs: ``python build_fmu.py [--out DIR]`` (default ``build/``); see ``fmu_src/build.py``."""

import sys

from pig_transit_fmu.build import main

if __name__ == "__main__":
    sys.exit(main())
