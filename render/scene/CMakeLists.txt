# Scene renderer (OSMesa): filled in by issue 5 work.
