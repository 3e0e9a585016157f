# Owned by the shapes work (issue 3); replaced when that lands.
