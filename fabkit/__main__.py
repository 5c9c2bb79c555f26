from fabkit.cli import main

raise SystemExit(main())
