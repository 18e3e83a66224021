import sys

from studies.paper_study.cli import main

sys.exit(main())
