"""A command's options as markdown tables, one per argument group, made from its argparse parser
(so the page cannot drift from ``--help``)."""

import argparse
import re


def parser_markdown(parser: argparse.ArgumentParser, title: str, intro: list[str], skip=("help",)) -> str:
    """``# title``, the ``intro`` lines, then a table per group: option (with its choices or value
    name), default (on/off for switches), meaning (the help without its "(default: ...)")."""
    out = [f"# {title}", "", *intro, ""]
    for group in parser._action_groups:
        actions = [a for a in group._group_actions if a.option_strings and a.dest not in skip]
        if not actions:
            continue
        out += [f"## {group.title}", "", "| option | default | meaning |", "|---|---|---|"]
        for action in actions:
            flags = " / ".join(f"`{flag}`" for flag in action.option_strings)
            if action.choices:
                flags += " " + "\\|".join(str(c) for c in action.choices)
            elif action.nargs != 0 and not isinstance(action, argparse.BooleanOptionalAction):
                flags += f" {action.metavar or action.dest.upper()}"
            default = action.default
            shown = "" if default is None or default is argparse.SUPPRESS else (
                ("on" if default else "off") if isinstance(default, bool) else f"{default}")
            meaning = re.sub(r"\(default: [^,)]*, the paper's\)", "(the paper's)", action.help or "")
            meaning = re.sub(r" ?\(default: [^)]*\)", "", meaning).replace("|", "\\|")
            out.append(f"| {flags} | {shown} | {meaning} |")
        out.append("")
    return "\n".join(out)
