"""The report of ``flapmech reproduce``: one self-contained HTML page, summary.json and figures.

- ``reproduce``: the steps, in the paper's order.
- ``html``: the page builder; every reported number goes through ``Page.num`` into summary.json.
- ``comparison``: every number the paper states, its basis (input, enforced, reproduced, differs) and
  the tolerance that counts as agreement.
- ``discrepancies``: docs/paper-discrepancies.md, read and rendered with a link target per item.
- ``figures``: figures no physics module draws, and deterministic PNG/SVG saving.
"""
