import sys

from mnhs_taichi.study.cli import main

if __name__ == "__main__":
    sys.exit(main())
