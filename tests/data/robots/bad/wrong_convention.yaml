name: bad
convention: modified_dh
joints: []
