"""``python -m reactor_designer``: the same CLI as the ``reactor-designer`` command."""
from .cli import main

if __name__ == "__main__":
    main()
