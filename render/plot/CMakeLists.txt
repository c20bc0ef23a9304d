# Paper figures (FreeType): filled in by issue 5 work.
