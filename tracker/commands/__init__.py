"""Sub-commands of the ``tracker`` CLI, one module each with ``register(subparsers)``.

``register`` adds the sub-parser and sets ``func`` (``args -> exit status``) as its default.
"""

#: The sub-command modules, in the order ``tracker --help`` lists them.
COMMAND_MODULES = (
    "tracker.commands.run",
    "tracker.commands.simulate",
    "tracker.commands.track",
    "tracker.commands.compare",
    "tracker.commands.paper",
)
