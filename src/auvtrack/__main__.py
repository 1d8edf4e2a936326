from auvtrack.cli import main

raise SystemExit(main())
