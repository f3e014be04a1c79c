//! What a catalogue model is, from its category, name and tags ([`FurnitureClass::of`]).
//!
//! The rule is an ordered list; the first item that matches wins. *Name* tests are on the
//! lower-cased catalogue name (*has* = substring, *word* = a whole word), *tag* tests on the
//! lower-cased tags, *category* on the lower-cased category.
//!
//! 1. `Window`: category *doors and windows*, name has *window* or *shutter*.
//! 2. `Door`: category *doors and windows*, name has *door*.
//! 3. `Person`: category *characters*, tag *human* (animals are `Other`).
//! 4. Category *lights*: `CeilingLight` if the name has *ceiling*, *chandelier*, *pendant*,
//!    *hanging*, *fluorescent* or *track* or a tag is *ceiling*/*pendant*; `Other` for
//!    candles and flashlights; `Lamp` otherwise (desk, floor, wall and street lamps).
//! 5. `Bicycle`: name word *bicycle*, *bike* or *tricycle*, or tag *bicycle*, outside
//!    *miscellaneous* (the indoor bike).
//! 6. `Bush`: name has *bush* or *hedge*.
//! 7. `Tree`: category *exterior* and (tag *tree*, or name has *tree* or *palm*).
//! 8. `Plant`: name has *plant*, *cactus*, *bonsai*, *orchid*, *tulip*, *lily*, *flower*,
//!    *yucca*, *spathiphyllum*, *ficus*, *bamboo* or *christmas tree*, or tag *flowers*.
//! 9. `Fence`: name has *fence* or *railing*.
//! 10. `Radiator`: name has *radiator*.
//! 11. `Rug`: name has *rug*, *carpet*, *bathmat*, *doormat* or *tatami*, or tag
//!     *rug*/*carpet*.
//! 12. `Picture`: name word *frame* with tag *picture*, or name has *painting*, *poster* or
//!     *white board*.
//! 13. `Tv`: name word *tv* or has *television*, but not *stand*, *remote* or *cabinet*.
//! 14. `Bench`: name has *bench* (not *abdominal*, *work*), or category *exterior* with name
//!     word *bank* (Scopia's Spanish "banco").
//! 15. `Sofa`: name has *sofa* or *couch*.
//! 16. `Bed`: name word *bed*, or has *futon*, *crib*, *mattress* or *bunk*, but not *bedside*.
//! 17. `Chair`: name has *chair*, *stool*, *seat* or *puff*, or tag *seat*/*chair*, except
//!     *wheelchair* and category *vehicles* (the Seat Leon car).
//! 18. `Desk`: name has *desk* or *technical table*.
//! 19. `Table`: name has *table* (bedside tables included), outside *miscellaneous* (pool,
//!     football and table-tennis tables) and not *changing* or *dressing* tables.
//! 20. `Wardrobe`: name has *wardrobe*, *cupboard*, *closet*, *chest*, *dresser*, *drawers*,
//!     *filing cabinet* or *locker*, outside *kitchen*.
//! 21. `Kitchen`: category *kitchen*, name has *cabinet*, *fridge*, *refrigerator*, *oven*,
//!     *stove*, *cooker*, *cooktop*, *sink*, *hood*, *freezer*, *island*, *washing machine*,
//!     *dryer* or *dishwasher* (the counter-sized pieces, not the utensils).
//! 22. `Shelf`: name has *shelf*, *shelves*, *bookcase*, *bookshelf*, *tv stand*,
//!     *television cabinet* or *contemporary living* (a wall unit).
//! 23. `Bathroom`: category *bathroom*, name has *bath*, *toilets*, *basin*, *vanity*,
//!     *shower*, *urinal*, *bidet* or *lavatory*, but not *brush*, *paper*, *towel* or *head*
//!     (the fixtures, not the toiletries).
//! 24. `Other`: everything else (vehicles, animals, appliances, utensils, toys, clothes, …).

use super::CatalogEntry;

/// What a catalogue model is, for generators picking models ([`FurnitureClass::of`] gives
/// the rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FurnitureClass {
    /// Dining, coffee, side and bedside tables.
    Table,
    /// Chairs, armchairs, stools, deck chairs.
    Chair,
    /// Sofas and couches.
    Sofa,
    /// Beds, cribs, futons.
    Bed,
    /// Wardrobes, cupboards, chests of drawers.
    Wardrobe,
    /// Shelves and bookcases, TV stands.
    Shelf,
    /// Kitchen cabinets and large appliances.
    Kitchen,
    /// Televisions and screens.
    Tv,
    /// Desk, floor, wall and street lamps.
    Lamp,
    /// Potted plants and flowers.
    Plant,
    /// Rugs, carpets, mats.
    Rug,
    /// Framed pictures and boards on walls.
    Picture,
    /// Radiators.
    Radiator,
    /// Ceiling lights and chandeliers.
    CeilingLight,
    /// Baths, basins, toilets, showers.
    Bathroom,
    /// Desks.
    Desk,
    /// Trees.
    Tree,
    /// Bushes and hedges.
    Bush,
    /// Benches.
    Bench,
    /// Fences and railings.
    Fence,
    /// Bicycles, tricycles, kick scooters.
    Bicycle,
    /// Doors.
    Door,
    /// Windows.
    Window,
    /// People.
    Person,
    /// Anything else.
    Other,
}

impl FurnitureClass {
    /// Every class, in declaration order.
    pub const ALL: [FurnitureClass; 25] = [
        Self::Table,
        Self::Chair,
        Self::Sofa,
        Self::Bed,
        Self::Wardrobe,
        Self::Shelf,
        Self::Kitchen,
        Self::Tv,
        Self::Lamp,
        Self::Plant,
        Self::Rug,
        Self::Picture,
        Self::Radiator,
        Self::CeilingLight,
        Self::Bathroom,
        Self::Desk,
        Self::Tree,
        Self::Bush,
        Self::Bench,
        Self::Fence,
        Self::Bicycle,
        Self::Door,
        Self::Window,
        Self::Person,
        Self::Other,
    ];

    /// The class of a catalogue entry by the rule of the [module docs](self).
    pub fn of(entry: &CatalogEntry) -> Self {
        classify(&entry.category, &entry.name, &entry.tags)
    }
}

/// [`FurnitureClass::of`] on the raw fields.
pub fn classify(category: &str, name: &str, tags: &[String]) -> FurnitureClass {
    use FurnitureClass as C;
    let category = category.to_lowercase();
    let name = name.to_lowercase();
    let tags: Vec<String> = tags.iter().map(|t| t.trim().to_lowercase()).collect();
    let words: Vec<&str> = name.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty()).collect();
    let has = |ks: &[&str]| ks.iter().any(|k| name.contains(k));
    let word = |ks: &[&str]| ks.iter().any(|k| words.contains(k));
    let tag = |ks: &[&str]| ks.iter().any(|k| tags.iter().any(|t| t == k));
    let cat = |c: &str| category == c;

    if cat("doors and windows") {
        if has(&["window", "shutter"]) {
            return C::Window;
        }
        if has(&["door"]) {
            return C::Door;
        }
    }
    if cat("characters") && tag(&["human"]) {
        return C::Person;
    }
    if cat("lights") {
        if has(&["ceiling", "chandelier", "pendant", "hanging", "fluorescent", "track"]) || tag(&["ceiling", "pendant"])
        {
            return C::CeilingLight;
        }
        if has(&["candle", "flashlight"]) {
            return C::Other;
        }
        return C::Lamp;
    }
    if (word(&["bicycle", "bike", "tricycle"]) || tag(&["bicycle"])) && !cat("miscellaneous") {
        return C::Bicycle;
    }
    if has(&["bush", "hedge"]) {
        return C::Bush;
    }
    if cat("exterior") && (tag(&["tree"]) || has(&["tree", "palm"])) {
        return C::Tree;
    }
    let plants = [
        "plant",
        "cactus",
        "bonsai",
        "orchid",
        "tulip",
        "lily",
        "flower",
        "yucca",
        "spathiphyllum",
        "ficus",
        "bamboo",
        "christmas tree",
    ];
    if has(&plants) || tag(&["flowers"]) {
        return C::Plant;
    }
    if has(&["fence", "railing"]) {
        return C::Fence;
    }
    if has(&["radiator"]) {
        return C::Radiator;
    }
    if has(&["rug", "carpet", "bathmat", "doormat", "tatami"]) || tag(&["rug", "carpet"]) {
        return C::Rug;
    }
    if (word(&["frame"]) && tag(&["picture"])) || has(&["painting", "poster", "white board"]) {
        return C::Picture;
    }
    if (word(&["tv"]) || has(&["television"])) && !has(&["stand", "remote", "cabinet"]) {
        return C::Tv;
    }
    if (has(&["bench"]) && !has(&["abdominal", "work"])) || (cat("exterior") && word(&["bank"])) {
        return C::Bench;
    }
    if has(&["sofa", "couch"]) {
        return C::Sofa;
    }
    if (word(&["bed"]) || has(&["futon", "crib", "mattress", "bunk"])) && !has(&["bedside"]) {
        return C::Bed;
    }
    let seat = has(&["chair", "stool", "seat", "puff"]) || tag(&["seat", "chair"]);
    if seat && !has(&["wheelchair"]) && !cat("vehicles") {
        return C::Chair;
    }
    if has(&["desk", "technical table"]) {
        return C::Desk;
    }
    if has(&["table"]) && !cat("miscellaneous") && !has(&["changing", "dressing"]) {
        return C::Table;
    }
    let storage = ["wardrobe", "cupboard", "closet", "chest", "dresser", "drawers", "filing cabinet", "locker"];
    if has(&storage) && !cat("kitchen") {
        return C::Wardrobe;
    }
    let kitchen = [
        "cabinet",
        "fridge",
        "refrigerator",
        "oven",
        "stove",
        "cooker",
        "cooktop",
        "sink",
        "hood",
        "freezer",
        "island",
        "washing machine",
        "dryer",
        "dishwasher",
    ];
    if cat("kitchen") && has(&kitchen) {
        return C::Kitchen;
    }
    let shelves =
        ["shelf", "shelves", "bookcase", "bookshelf", "tv stand", "television cabinet", "contemporary living"];
    if has(&shelves) {
        return C::Shelf;
    }
    let fixtures = ["bath", "toilets", "basin", "vanity", "shower", "urinal", "bidet", "lavatory"];
    if cat("bathroom") && has(&fixtures) && !has(&["brush", "paper", "towel", "head"]) {
        return C::Bathroom;
    }
    C::Other
}

#[cfg(test)]
mod tests {
    use super::*;
    use FurnitureClass as C;

    fn c(category: &str, name: &str, tags: &str) -> FurnitureClass {
        let tags: Vec<String> = tags.split(',').map(str::to_owned).collect();
        classify(category, name, &tags)
    }

    #[test]
    fn catalogue_names_land_in_their_classes() {
        let cases = [
            ("Doors and windows", "Double French window 3 panes", "Haussmann", C::Window),
            ("Doors and windows", "Window shutter", "", C::Window),
            ("Doors and windows", "Garage door", "", C::Door),
            ("Characters", "Sitting girl", "Human, Child, People", C::Person),
            ("Characters", "Cat", "Animal", C::Other),
            ("Lights", "Chandelier lamp", "Hanging, Pendant", C::CeilingLight),
            ("Lights", "Desk lamp", "", C::Lamp),
            ("Lights", "Candle", "Decoration", C::Other),
            ("Vehicles", "Bicycle", "SCPTS, Bike", C::Bicycle),
            ("Vehicles", "Scooter", "Bicycle, Bike", C::Bicycle),
            ("Miscellaneous", "Indoor bike", "Sport, Fitness", C::Other),
            ("Exterior", "High hedge", "Tree, Outdoor, Garden", C::Bush),
            ("Exterior", "Copper beech", "Tree, Outdoor, Garden", C::Tree),
            ("Exterior", "Bended coconut tree", "Outdoor, Garden", C::Tree),
            ("Living room", "Ficus", "Tree, Patio, Plant, Decoration", C::Plant),
            ("Exterior", "Spray bottle", "Outdoor, Garden, Plant", C::Other),
            ("Miscellaneous", "Iron railing", "Balcony", C::Fence),
            ("Bathroom", "Radiator", "Blend Swap, Heating, Towel", C::Radiator),
            ("Bathroom", "Bathmat", "Rug, Carpet", C::Rug),
            ("Miscellaneous", "Frame Chambord", "Photo, Picture, Decoration", C::Picture),
            ("Miscellaneous", "Camera", "Electronics, Photo, Picture", C::Other),
            ("Living room", "TV 16:9", "Electronics", C::Tv),
            ("Living room", "TV stand", "Blend Swap, Cabinet", C::Shelf),
            ("Living room", "TV remote control", "", C::Other),
            ("Exterior", "Little bank", "Outdoor, Garden", C::Bench),
            ("Living room", "Piano bench", "Blend Swap, Music", C::Bench),
            ("Miscellaneous", "Abdominal bench", "Sport", C::Other),
            ("Bedroom", "Convertible sofa BZ", "Bed", C::Sofa),
            ("Bedroom", "Bunk bed", "Kid", C::Bed),
            ("Bedroom", "Bedside table", "Nightstand", C::Table),
            ("Living room", "Armchair", "Seat", C::Chair),
            ("Miscellaneous", "Wheelchair", "Disabled", C::Other),
            ("Office", "Desk", "Blend Swap, Table", C::Desk),
            ("Office", "Wooden teak table", "", C::Table),
            ("Miscellaneous", "Pool table", "Billiard, Game", C::Other),
            ("Bedroom", "Wardrobe", "Closet", C::Wardrobe),
            ("Living room", "Full bookcase", "Bookshelf, Shelves", C::Shelf),
            ("Kitchen", "Lower corner cabinet", "Cupboard", C::Kitchen),
            ("Kitchen", "Upper shelves cabinet", "Blend Swap, Cupboard", C::Kitchen),
            ("Kitchen", "Toaster", "Appliance", C::Other),
            ("Bathroom", "Corner bathtub", "Round", C::Bathroom),
            ("Bathroom", "Toilet brush", "", C::Other),
            ("Bathroom", "Shower head and faucet", "", C::Other),
            ("Vehicles", "Renault Scenic", "Car", C::Other),
            ("Vehicles", "Seat Leon", "Car", C::Other),
        ];
        for (category, name, tags, want) in cases {
            assert_eq!(c(category, name, tags), want, "{category} / {name}");
        }
    }
}
