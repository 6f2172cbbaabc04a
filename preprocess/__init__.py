"""hydrosph.preprocess"""
