"""The imagistic, beat and no-gesture gesture libraries (docs/libraries.md) and the lightweight generator
that consumes them. The generator's API: `library_build.library.load_libraries`."""
