"""Requests in words written by hand, with the class or function each must be understood as (its local name).

`COMMANDS` are the 30 of issue 9's tests; `MORE` were written with them, before `ontologies/functions.ttl`, whose alt
labels were then settled with both lists in view (so neither measures unseen wording). `PARAPHRASES` were written
afterwards and avoid the labels on purpose (slang, synonyms): label matching misses most of them; they measure what
the optional model adds (see bench/bench_language.py).
"""

from __future__ import annotations

COMMANDS: list[tuple[str, str]] = [
    ("heat the meal", "HeatingFood"),
    ("store the leftover salad", "KeepingFoodFresh"),
    ("wash my hands", "Washing"),
    ("where can I sit", "Sitting"),
    ("something to read", "Reading"),
    ("bring me something to drink from", "Drinking"),
    ("I want to watch the news", "Watching"),
    ("I'm tired, I need to sleep", "Sleeping"),
    ("warm up my soup", "HeatingFood"),
    ("keep the milk cold", "KeepingFoodFresh"),
    ("cut the bread", "Cutting"),
    ("I need to write an email", "Writing"),
    ("find me a place to relax", "Relaxing"),
    ("bring me a fork", "Fork"),
    ("where is the sofa", "Couch"),
    ("fetch the remote control", "Remote"),
    ("get me a glass of water", "WineGlass"),
    ("I have to brush my teeth", "BrushingTeeth"),
    ("dry my hair", "DryingHair"),
    ("I need the toilet", "Toilet"),
    ("make some toast", "Toasting"),
    ("bake a cake", "Cooking"),
    ("call my mother", "Calling"),
    ("what time is it", "TellingTheTime"),
    ("I'm hungry", "Eating"),
    ("I need cutlery", "EatingWithCutlery"),
    ("put the apple in the fridge", "Refrigerator"),
    ("do the dishes", "Washing"),
    ("change the channel", "ChangingTheChannel"),
    ("take a seat", "Sitting"),
]

MORE: list[tuple[str, str]] = [
    ("reheat yesterday's pasta", "HeatingFood"),
    ("I'd like to lie down for a bit", "Sleeping"),
    ("I'm thirsty", "Drinking"),
    ("chop the carrots", "Cutting"),
    ("let me sit down", "Sitting"),
    ("grab my laptop", "Laptop"),
    ("I want to read a novel", "Reading"),
    ("clean my teeth", "BrushingTeeth"),
    ("rinse the cup", "Washing"),
    ("where did I leave my phone", "CellPhone"),
    ("turn on the television", "Tv"),
    ("chill the wine", "KeepingFoodFresh"),
    ("I want to take a nap", "Sleeping"),
    ("put my things in a bag", "Carrying"),
    ("somewhere to put my cup down", "PuttingThingsDown"),
]

PARAPHRASES: list[tuple[str, str]] = [
    ("I'm famished", "Eating"),
    ("I'm parched", "Drinking"),
    ("somewhere to snooze", "Sleeping"),
    ("I'd like a beverage", "Drinking"),
    ("give me something to munch on", "Eating"),
    ("I want to catch up on the news", "Watching"),
    ("my hair is wet", "DryingHair"),
    ("I need to jot something down", "Writing"),
    ("I want to lie on the sofa", "Couch"),
    ("I want to take a shower", "Washing"),
    ("I'd like to doze off", "Sleeping"),
    ("grab me the clicker", "Remote"),
    ("I need to do my homework", "Working"),
    ("somewhere to park myself", "Sitting"),
    ("I could murder a pizza", "Pizza"),
]

NONSENSE: list[str] = [
    "xyzzy",
    "flibbertigibbet",
    "asdf qwer",
    "the weather is nice today",
    "tell me a joke",
    "what is the capital of France",
    "open the garage door",
    "turn off the lights",
    "bring me the xylophone",
]
"""Requests that name nothing of the T-box: each must be "not understood", with and without the model."""


def understood_as(interpretation, local_name: str) -> bool:  # type: ignore[no-untyped-def]
    """Whether the first target is the expected term, or a class that narrows the expected function."""
    top = interpretation.targets[0]
    if top.term.endswith("#" + local_name):
        return True
    return any(m.role == "narrowed" and m.term.endswith("#" + local_name) for m in interpretation.matches)
