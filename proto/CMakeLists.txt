# proto: see issue 3
